(define (domain kitchen)
  (:requirements :strips)
  (:predicates (at ?x ?y) & (holding ?x)))

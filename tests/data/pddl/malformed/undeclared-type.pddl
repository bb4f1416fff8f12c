(define (domain kitchen)
  (:requirements :strips :typing)
  (:types item location - object)
  (:predicates (at ?x - itme ?y - location)))

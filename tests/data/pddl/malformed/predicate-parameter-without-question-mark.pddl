(define (domain kitchen)
  (:requirements :strips :typing)
  (:types item hand - object)
  (:predicates (holding hand - hand ?x - item)))

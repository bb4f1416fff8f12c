(define (domain kitchen)
  (:requirements :strips :typing)
  (:types item location - object)
  (:predicates
    (at ?x - item ?y - location)
    (at ?x - item)))

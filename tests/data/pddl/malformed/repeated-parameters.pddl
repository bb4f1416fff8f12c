(define (domain kitchen)
  (:requirements :strips :typing)
  (:types item location - object)
  (:predicates (at ?x - item ?y - location))
  (:action drop
    :parameters (?x - item)
    :parameters (?x - item ?y - location)
    :effect (at ?x ?y)))

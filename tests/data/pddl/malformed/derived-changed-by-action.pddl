(define (domain kitchen)
  (:requirements :strips :typing :derived-predicates)
  (:types item location - object)
  (:predicates (at ?x - item ?y - location) (free ?y - location))
  (:derived (free ?y - location) (not (exists (?x - item) (at ?x ?y))))
  (:action clear
    :parameters (?y - location)
    :effect (free ?y)))

(define (domain kitchen)
  (:requirements :strips :typing)
  (:types item location hand - object)
  (:predicates (at ?x - item ?y - location) (holding ?z - hand ?x - item) (handempty ?z - hand))
  (:action pickup
    :parameters (?x - item ?y - location ?z - hand)
    :precondition (and (at ?x ?y) (handempty ?z))
    :effect (and (holding ?h ?x) (not (at ?x ?y)))))

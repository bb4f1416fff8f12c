(define (domain kitchen)
  (:requirements :strips :typing)
  (:types item location hand - object)
  (:predicates (at ?x - item ?y - location) (holding ?z - hand ?x - item) (handempty ?z - hand))
  (:action chill
    :parameters (?x - item ?z - hand)
    :precondition (holding ?z ?x)
    :effect (at ?x fridge)))

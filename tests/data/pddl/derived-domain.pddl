; A derived predicate: a location is reachable when it is open or not a container.
(define (domain derived-kitchen)
  (:requirements :strips :typing :derived-predicates :negative-preconditions)
  (:types item location - object container - location)
  (:predicates
    (at ?x - item ?y - location)
    (holding ?x - item)
    (open ?c - container)
    (reachable ?y - location))
  (:derived (reachable ?y - location)
    (or (open ?y) (not (exists (?c - container) (= ?c ?y)))))
  (:action pick
    :parameters (?x - item ?y - location)
    :precondition (and (at ?x ?y) (reachable ?y))
    :effect (and (holding ?x) (not (at ?x ?y))))
  (:action put
    :parameters (?x - item ?y - location)
    :precondition (and (holding ?x) (reachable ?y))
    :effect (and (at ?x ?y) (not (holding ?x)))))

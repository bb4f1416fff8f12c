; A recursive derived predicate: a place can be reached through doors.
(define (domain recursive-kitchen)
  (:requirements :strips :typing :derived-predicates)
  (:types item place - object)
  (:predicates
    (at ?x - item ?p - place)
    (robot-at ?p - place)
    (door ?a ?b - place)
    (reachable ?a ?b - place))
  (:derived (reachable ?a ?b - place)
    (or (door ?a ?b)
        (exists (?c - place) (and (door ?a ?c) (reachable ?c ?b)))))
  (:action go
    :parameters (?a ?b - place)
    :precondition (and (robot-at ?a) (reachable ?a ?b))
    :effect (and (robot-at ?b) (not (robot-at ?a)))))

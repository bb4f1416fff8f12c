(define (domain rover)
  (:requirements :typing :numeric-fluents)
  (:types rover place)
  (:predicates (at ?r - rover ?p - place))
  (:functions (fuel ?r - rover))
  (:action drive
    :parameters (?r - rover ?a ?b - place)
    :precondition (at ?r ?a)
    :effect (and (at ?r ?b) (not (at ?r ?a)) (decrease (fuel ?r) 1))))

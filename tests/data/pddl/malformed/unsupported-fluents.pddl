(define (domain rover)
  (:requirements :typing :fluents)
  (:types rover place)
  (:predicates (at ?r - rover ?p - place))
  (:functions (total-cost) (distance ?a ?b - place))
  (:action drive
    :parameters (?r - rover ?a ?b - place)
    :precondition (at ?r ?a)
    :effect (and (at ?r ?b) (not (at ?r ?a)) (increase (distance ?a ?b) 1))))

(define (domain rover)
  (:requirements :typing)
  (:types rover place)
  (:predicates (at ?r - rover ?p - place))
  (:functions (fuel ?r - rover))
  (:action drive
    :parameters (?r - rover ?a ?b - place)
    :precondition (and (at ?r ?a) (< 0 (fuel ?r)))
    :effect (and (at ?r ?b) (not (at ?r ?a)))))

(define (domain rover)
  (:requirements :typing)
  (:types rover place)
  (:predicates (at ?r - rover ?p - place))
  (:durative-action drive
    :parameters (?r - rover ?a ?b - place)
    :duration (= ?duration 5)
    :condition (at start (at ?r ?a))
    :effect (and (at start (not (at ?r ?a))) (at end (at ?r ?b)))))

; Action costs only, under :numeric-fluents: taken.
(define (domain numeric-costs)
  (:requirements :typing :numeric-fluents)
  (:types item place)
  (:predicates (at ?x - item ?p - place))
  (:functions (total-cost) - number (distance ?a ?b - place) - number)
  (:action move
    :parameters (?x - item ?a ?b - place)
    :precondition (at ?x ?a)
    :effect (and (at ?x ?b) (not (at ?x ?a)) (increase (total-cost) (distance ?a ?b)))))

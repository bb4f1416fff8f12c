; Plain STRIPS, no types: places and things are told apart by predicates.
(define (domain untyped-kitchen)
  (:requirements :strips)
  (:predicates (at ?x ?y) (place ?y) (thing ?x) (holding ?x) (handempty))
  (:action pick-up
    :parameters (?x ?y)
    :precondition (and (thing ?x) (place ?y) (at ?x ?y) (handempty))
    :effect (and (holding ?x) (not (at ?x ?y)) (not (handempty))))
  (:action put-down
    :parameters (?x ?y)
    :precondition (and (holding ?x) (place ?y))
    :effect (and (at ?x ?y) (handempty) (not (holding ?x)))))

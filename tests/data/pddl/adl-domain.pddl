; ADL connectives: or, imply, exists, forall, when, equality.
(define (domain adl-kitchen)
  (:requirements :adl)
  (:types item location - object container - location)
  (:predicates
    (at ?x - item ?y - location)
    (holding ?x - item)
    (handempty)
    (open ?c - container)
    (dirty ?x - item)
    (clean ?y - location))
  (:action pickup
    :parameters (?x - item ?y - location)
    :precondition (and (at ?x ?y) (handempty)
                       (or (not (exists (?c - container) (= ?c ?y))) (open ?y)))
    :effect (and (holding ?x) (not (at ?x ?y)) (not (handempty))))
  (:action putdown
    :parameters (?x - item ?y - location)
    :precondition (and (holding ?x) (imply (dirty ?x) (not (clean ?y))))
    :effect (and (at ?x ?y) (handempty) (not (holding ?x))
                 (when (dirty ?x) (not (clean ?y)))))
  (:action wipe
    :parameters (?y - location)
    :precondition (and (handempty) (forall (?x - item) (not (at ?x ?y))))
    :effect (clean ?y))
  (:action sweep-all
    :parameters ()
    :precondition (handempty)
    :effect (forall (?y - location) (when (not (open ?y)) (clean ?y))))
  (:action open-it
    :parameters (?c - container)
    :precondition ()
    :effect (open ?c)))

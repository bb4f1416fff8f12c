; Sections in the order its author thought of them; Fast Downward reads it with
; warnings, unified-planning's reader wants :constants before :predicates.
(define (domain unordered-kitchen)
  (:predicates (at ?x - thing ?p - spot) (holding ?x - thing) (free))
  (:requirements :strips :typing)
  (:types thing spot)
  (:action grab
    :parameters (?x - thing ?p - spot)
    :precondition (and (at ?x ?p) (free))
    :effect (and (holding ?x) (not (at ?x ?p)) (not (free))))
  (:constants sink stove - spot)
  (:action drop
    :parameters (?x - thing ?p - spot)
    :precondition (holding ?x)
    :effect (and (at ?x ?p) (free) (not (holding ?x)))))

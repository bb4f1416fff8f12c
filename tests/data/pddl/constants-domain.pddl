;; A domain that names its places itself (constants) and lets a hand hold
;; either a cup or a plate.
(define (domain fixed-kitchen)
  (:requirements :strips :typing :equality :negative-preconditions)
  (:types
    cup plate - dish
    dish hand place - object
    shelf cupboard - place)
  (:constants
    top-shelf - shelf
    wall-cupboard - cupboard
    right-hand - hand)
  (:predicates
    (at ?d - dish ?p - place)
    (holding ?h - hand ?d - (either cup plate))
    (empty ?h - hand)
    (opened ?c - cupboard))
  (:action take
    :parameters (?d - (either cup plate) ?p - place ?h - hand)
    :precondition (and (at ?d ?p) (empty ?h))
    :effect (and (holding ?h ?d) (not (at ?d ?p)) (not (empty ?h))))
  (:action place
    :parameters (?d - dish ?p - place ?h - hand)
    :precondition (and (holding ?h ?d) (not (= ?p wall-cupboard)))
    :effect (and (at ?d ?p) (empty ?h) (not (holding ?h ?d))))
  (:action place-inside
    :parameters (?d - dish ?c - cupboard ?h - hand)
    :precondition (and (holding ?h ?d) (opened ?c))
    :effect (and (at ?d ?c) (empty ?h) (not (holding ?h ?d))))
  (:action open-door
    :parameters (?c - cupboard ?h - hand)
    :precondition (and (empty ?h) (not (opened ?c)))
    :effect (opened ?c))
  (:action close-door
    :parameters (?c - cupboard ?h - hand)
    :precondition (and (empty ?h) (opened ?c))
    :effect (not (opened ?c))))

; The kitchen domain of groundsym.
;
; Items are moved between locations by one or more hands. Locations are either
; surfaces (table, counter, shelf: always accessible) or containers (fridge,
; cupboard, drawer: accessible only while open). Learned location symbols are
; added as constants of type surface or container by `groundsym extend`, from
; each symbol's preposition ("on" -> surface, "in" -> container).
; A problem states (accessible ?y) for every surface and every open container.
(define (domain kitchen)
  (:requirements :strips :typing :negative-preconditions)
  (:types
    item location hand - object
    container surface - location)
  (:predicates
    (at ?x - item ?y - location)
    (holding ?z - hand ?x - item)
    (handempty ?z - hand)
    (open ?c - container)
    (accessible ?y - location))

  ; Take item ?x from location ?y with hand ?z.
  (:action pickup
    :parameters (?x - item ?y - location ?z - hand)
    :precondition (and (at ?x ?y) (accessible ?y) (handempty ?z))
    :effect (and (holding ?z ?x) (not (handempty ?z)) (not (at ?x ?y))))

  ; Put item ?x held in hand ?z down at location ?y (paper Section I).
  (:action putdown
    :parameters (?x - item ?y - location ?z - hand)
    :precondition (and (holding ?z ?x) (accessible ?y))
    :effect (and (at ?x ?y) (handempty ?z) (not (holding ?z ?x))))

  ; Open a container; the hand must be free to pull the door or drawer.
  (:action open
    :parameters (?c - container ?z - hand)
    :precondition (and (not (open ?c)) (handempty ?z))
    :effect (and (open ?c) (accessible ?c)))

  (:action close
    :parameters (?c - container ?z - hand)
    :precondition (and (open ?c) (handempty ?z))
    :effect (and (not (open ?c)) (not (accessible ?c))))

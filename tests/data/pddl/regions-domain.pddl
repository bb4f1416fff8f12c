; A kitchen in another lab's words: items are at regions, and the robot puts
; things down "to" a region. The type line lists `region` as a subtype of
; itself, as people write it; Fast Downward takes it.
(define (domain region-kitchen)
  (:requirements :strips :typing)
  (:types
    item - object
    robot region container - region
    gripper)
  (:predicates
    (item-at ?i - item ?r - region)
    (robot-at ?b - robot ?r - region)
    (in-gripper ?g - gripper ?i - item)
    (free ?g - gripper)
    (is-open ?c - container))
  (:action pick_from_region
    :parameters (?b - robot ?g - gripper ?i - item ?r - region)
    :precondition (and (robot-at ?b ?r) (item-at ?i ?r) (free ?g))
    :effect (and (in-gripper ?g ?i) (not (item-at ?i ?r)) (not (free ?g))))
  (:action putdown_to_region
    :parameters (?b - robot ?g - gripper ?i - item ?r - region)
    :precondition (and (robot-at ?b ?r) (in-gripper ?g ?i))
    :effect (and (item-at ?i ?r) (free ?g) (not (in-gripper ?g ?i))))
  (:action open-container
    :parameters (?b - robot ?c - container)
    :precondition (and (robot-at ?b ?c) (not (is-open ?c)))
    :effect (is-open ?c))
  (:action close-container
    :parameters (?b - robot ?c - container)
    :precondition (and (robot-at ?b ?c) (is-open ?c))
    :effect (not (is-open ?c)))
  (:action move
    :parameters (?b - robot ?from ?to - region)
    :precondition (robot-at ?b ?from)
    :effect (and (robot-at ?b ?to) (not (robot-at ?b ?from)))))

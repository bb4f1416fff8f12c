(define (domain coin)
  (:requirements :typing)
  (:types coin)
  (:predicates (heads ?c - coin))
  (:constraints (always (exists (?c - coin) (heads ?c))))
  (:action flip
    :parameters (?c - coin)
    :effect (heads ?c)))

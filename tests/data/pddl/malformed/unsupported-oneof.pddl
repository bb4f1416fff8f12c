(define (domain coin)
  (:requirements :typing :non-deterministic)
  (:types coin)
  (:predicates (heads ?c - coin) (tails ?c - coin))
  (:action toss
    :parameters (?c - coin)
    :effect (oneof (heads ?c) (tails ?c))))

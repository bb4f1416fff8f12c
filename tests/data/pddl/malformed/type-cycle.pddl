(define (domain kitchen)
  (:requirements :strips :typing)
  (:types
    container - location
    location - container)
  (:predicates (open ?c - container)))

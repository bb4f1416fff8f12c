; What Fast Downward reads although PDDL's letter says otherwise; no spatial predicate.
(define (domain workshop)
  (:requirements :typing)
  (:types screw compressor)
  (:predicates (fits ?s - screw ?c -compressor)
               (in ?obj ?obj)
               (fastened ?s - screw))
  (:action fasten
    :parameters (?s - screw ?c - compressor)
    :precondition (and (fits ?s ?c) (not (fastened ?s)))
    :effect (and (fastened ?s) (in ?s ?c))))

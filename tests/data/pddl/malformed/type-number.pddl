(define (domain philosophers)
  (:requirements :typing)
  (:types process number)
  (:predicates (at ?p - process ?n - number)))

(define (problem p1)
  (:objects cup - item table - surface hand - hand)
  (:init (at cup table) (handempty hand))
  (:goal (holding hand cup)))

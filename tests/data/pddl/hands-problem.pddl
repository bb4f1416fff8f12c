; An object named like its type (hand - hand), and a table that the extended
; domain may also declare.
(define (problem hands-1)
  (:domain kitchen)
  (:objects
    cup - item
    table - surface
    fridge - container
    hand - hand)
  (:init
    (at cup table)
    (accessible table)
    (handempty hand))
  (:goal (and (at cup fridge) (not (open fridge)))))

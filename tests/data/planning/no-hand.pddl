; Unsolvable: there is no hand to carry the milk to the fridge.
(define (problem no-hand)
  (:domain kitchen)
  (:objects
    milk-1 - item
    fridge - container
    table - surface)
  (:init
    (at milk-1 table)
    (accessible table))
  (:goal (and (at milk-1 fridge))))

; Clear the breakfast table: every item back to its home, every container closed.
(define (problem stow-away-1)
  (:domain kitchen)
  (:objects
    cup-1 plate-1 knife-1 milk-1 cereal-1 - item
    fridge cupboard drawer - container
    table counter shelf - surface
    hand - hand)
  (:init
    (at cup-1 table)
    (at plate-1 table)
    (at knife-1 table)
    (at milk-1 table)
    (at cereal-1 table)
    (handempty hand)
    (accessible table)
    (accessible counter)
    (accessible shelf))
  (:goal (and
    (at cup-1 cupboard)
    (at plate-1 cupboard)
    (at knife-1 drawer)
    (at milk-1 fridge)
    (at cereal-1 shelf)
    (not (open fridge))
    (not (open cupboard))
    (not (open drawer)))))

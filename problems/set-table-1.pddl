; Set the table for breakfast: cup, plate, knife, milk and cereal from where they
; are kept, with every container closed to begin with.
(define (problem set-table-1)
  (:domain kitchen)
  (:objects
    cup-1 plate-1 knife-1 milk-1 cereal-1 - item
    fridge cupboard drawer - container
    table counter shelf - surface
    hand - hand)
  (:init
    (at cup-1 cupboard)
    (at plate-1 cupboard)
    (at knife-1 drawer)
    (at milk-1 fridge)
    (at cereal-1 shelf)
    (handempty hand)
    (accessible table)
    (accessible counter)
    (accessible shelf))
  (:goal (and
    (at cup-1 table)
    (at plate-1 table)
    (at knife-1 table)
    (at milk-1 table)
    (at cereal-1 table))))

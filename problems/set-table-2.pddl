; Set the table while the robot already holds the milk and the fridge stands open;
; the cup is on the counter and one plate is already on the table.
(define (problem set-table-2)
  (:domain kitchen)
  (:objects
    cup-1 plate-1 plate-2 knife-1 milk-1 - item
    fridge cupboard drawer - container
    table counter shelf - surface
    hand - hand)
  (:init
    (at cup-1 counter)
    (at plate-1 table)
    (at plate-2 cupboard)
    (at knife-1 drawer)
    (holding hand milk-1)
    (open fridge)
    (accessible fridge)
    (accessible table)
    (accessible counter)
    (accessible shelf))
  (:goal (and
    (at cup-1 table)
    (at plate-1 table)
    (at knife-1 table)
    (at milk-1 table)
    (not (open fridge)))))

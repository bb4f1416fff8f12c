; Stow away with two hands and the cupboard left open: the juice and the butter go to
; the fridge, the bowl to the cupboard, the spoon to the drawer; all closed at the end.
(define (problem stow-away-2)
  (:domain kitchen)
  (:objects
    juice-1 butter-1 bowl-1 spoon-1 - item
    fridge cupboard drawer - container
    table counter shelf - surface
    left right - hand)
  (:init
    (at juice-1 table)
    (at butter-1 table)
    (at bowl-1 counter)
    (at spoon-1 table)
    (handempty left)
    (handempty right)
    (open cupboard)
    (accessible cupboard)
    (accessible table)
    (accessible counter)
    (accessible shelf))
  (:goal (and
    (at juice-1 fridge)
    (at butter-1 fridge)
    (at bowl-1 cupboard)
    (at spoon-1 drawer)
    (not (open fridge))
    (not (open cupboard))
    (not (open drawer)))))

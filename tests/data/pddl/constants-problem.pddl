(define (problem fixed-kitchen-1)
  (:domain fixed-kitchen)
  (:objects
    cup-1 - cup
    plate-1 - plate
    table - place)
  (:init
    (at cup-1 table)
    (at plate-1 table)
    (empty right-hand))
  (:goal (and (at cup-1 top-shelf) (at plate-1 wall-cupboard) (not (opened wall-cupboard)))))

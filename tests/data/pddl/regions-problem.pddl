(define (problem region-kitchen-1)
  (:domain region-kitchen)
  (:objects
    mug bowl - item
    pr2 - robot
    sink counter - region
    fridge - container
    left - gripper)
  (:init
    (robot-at pr2 sink)
    (item-at mug sink)
    (item-at bowl counter)
    (free left))
  (:goal (and (item-at mug counter) (item-at bowl fridge))))

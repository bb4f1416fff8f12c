; A static cost left undefined where no plan needs it (distance fridge fridge).
(define (problem costly-2)
  (:domain costly-kitchen)
  (:objects milk - item fridge table - location r1 - robot)
  (:init
    (at milk fridge) (robot-at r1 fridge) (free r1)
    (= (total-cost) 0)
    (= (distance fridge table) 3) (= (distance table fridge) 3))
  (:goal (at milk table))
  (:metric minimize (total-cost)))

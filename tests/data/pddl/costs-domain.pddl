; Action costs: moving is dearer than handling.
(DEFINE (DOMAIN Costly-Kitchen)
  (:REQUIREMENTS :STRIPS :TYPING :ACTION-COSTS)
  (:TYPES Item Location Robot)
  (:PREDICATES
    (At ?X - Item ?Y - Location)      ; where an item is
    (Robot-At ?R - Robot ?Y - Location)
    (Carrying ?R - Robot ?X - Item)
    (Free ?R - Robot))
  (:FUNCTIONS (total-cost) - number
              (distance ?a ?b - Location) - number)
  (:ACTION Go
    :PARAMETERS (?R - Robot ?A ?B - Location)
    :PRECONDITION (Robot-At ?R ?A)
    :EFFECT (AND (Robot-At ?R ?B) (NOT (Robot-At ?R ?A))
                 (INCREASE (total-cost) (distance ?A ?B))))
  (:ACTION Grab
    :PARAMETERS (?R - Robot ?X - Item ?Y - Location)
    :PRECONDITION (AND (Robot-At ?R ?Y) (At ?X ?Y) (Free ?R))
    :EFFECT (AND (Carrying ?R ?X) (NOT (At ?X ?Y)) (NOT (Free ?R))
                 (INCREASE (total-cost) 1)))
  (:ACTION Drop
    :PARAMETERS (?R - Robot ?X - Item ?Y - Location)
    :PRECONDITION (AND (Robot-At ?R ?Y) (Carrying ?R ?X))
    :EFFECT (AND (At ?X ?Y) (Free ?R) (NOT (Carrying ?R ?X))
                 (INCREASE (total-cost) 1))))

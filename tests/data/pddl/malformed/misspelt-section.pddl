(define (domain kitchen)
  (:requirements :strips :typing)
  (:types item location - object)
  (:predicats (at ?x - item ?y - location)))

; Clutter: pick boxes out of a tightly packed block and put them down at discretised table locations.
; The same actions as Unpack; the difficulty is geometric. Locations are not listed in the problem:
; the scene discretises its regions at the run's resolution into location objects <region>_<i>_<j>.
(define (domain clutter)
  (:requirements :strips :typing :negative-preconditions :existential-preconditions)
  (:types box location region direction)
  (:predicates
    (at ?b - box ?l - location)           ; the box stands at the location
    (in ?l - location ?r - region)        ; static: the location lies in the region
    (holding ?b - box ?d - direction)     ; the box is in the hand, grasped from direction ?d
    (handempty))
  (:action pick-up
    :parameters (?b - box ?l - location ?d - direction)
    :precondition (and (handempty) (at ?b ?l))
    :effect (and (holding ?b ?d) (not (handempty)) (not (at ?b ?l))))
  (:action put-down
    :parameters (?b - box ?l - location ?d - direction)
    :precondition (holding ?b ?d)
    :effect (and (at ?b ?l) (handempty) (not (holding ?b ?d)))))

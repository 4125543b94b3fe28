; Regrasp: a box is grasped from one of five directions (four sides and the top); a box held from a side
; may have to be put down and grasped again from another direction.
; Locations are not listed in the problem: the scene discretises its regions into location objects.
(define (domain regrasp)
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

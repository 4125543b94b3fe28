; Stack: build towers of boxes on a table, the TAMP form of blocksworld. A region lies on top of
; every box and moves with it; a box with another on it cannot be picked up.
(define (domain stack)
  (:requirements :strips :typing :negative-preconditions :existential-preconditions)
  (:types box location region direction)
  (:predicates
    (at ?b - box ?l - location)           ; the box stands at the location
    (in ?l - location ?r - region)        ; static: the location lies in the region
    (surface ?r - region ?b - box)        ; static: the region is the top face of the box
    (holding ?b - box ?d - direction)     ; the box is in the hand, grasped from direction ?d
    (handempty))
  (:action pick-up
    :parameters (?b - box ?l - location ?d - direction)
    :precondition (and (handempty) (at ?b ?l)
                       ; nothing stands on the box
                       (not (exists (?r - region ?t - location ?x - box)
                                    (and (surface ?r ?b) (in ?t ?r) (at ?x ?t)))))
    :effect (and (holding ?b ?d) (not (handempty)) (not (at ?b ?l))))
  (:action put-down
    :parameters (?b - box ?l - location ?d - direction)
    :precondition (and (holding ?b ?d)
                       (not (exists (?x - box) (at ?x ?l)))          ; the location is free
                       (not (exists (?r - region) (and (in ?l ?r) (surface ?r ?b)))))   ; not on itself
    :effect (and (at ?b ?l) (handempty) (not (holding ?b ?d)))))

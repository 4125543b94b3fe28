; Pack: pick boxes up and put them down at free locations; a location holds one box at a time.
; Locations are not listed in the problem: the scene discretises its regions into location objects.
(define (domain pack)
  (:requirements :strips :typing :negative-preconditions :existential-preconditions)
  (:types box location region direction)
  (:predicates
    (at ?b - box ?l - location)           ; the box stands at the location
    (in ?l - location ?r - region)        ; static: the location lies in the region
    (occupied ?l - location)              ; a box stands there
    (holding ?b - box ?d - direction)
    (handempty))
  (:action pick-up
    :parameters (?b - box ?l - location ?d - direction)
    :precondition (and (handempty) (at ?b ?l))
    :effect (and (holding ?b ?d) (not (handempty)) (not (at ?b ?l)) (not (occupied ?l))))
  (:action put-down
    :parameters (?b - box ?l - location ?d - direction)
    :precondition (and (holding ?b ?d) (not (occupied ?l)))
    :effect (and (at ?b ?l) (occupied ?l) (handempty) (not (holding ?b ?d)))))

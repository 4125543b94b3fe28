; A robot with two hands (grippers) ferries balls between rooms.
; Each gripper holds at most one ball; the robot moves between any two rooms.
(define (domain gripper)
  (:requirements :strips :typing)
  (:types room ball gripper)
  (:predicates
    (robot-at ?r - room)                 ; the robot is in room ?r
    (ball-at ?b - ball ?r - room)        ; ball ?b lies in room ?r
    (free ?g - gripper)                  ; gripper ?g holds nothing
    (carries ?g - gripper ?b - ball))    ; gripper ?g holds ball ?b

  (:action move
    :parameters (?from - room ?to - room)
    :precondition (robot-at ?from)
    :effect (and (robot-at ?to) (not (robot-at ?from))))

  (:action pick
    :parameters (?b - ball ?r - room ?g - gripper)
    :precondition (and (ball-at ?b ?r) (robot-at ?r) (free ?g))
    :effect (and (carries ?g ?b) (not (ball-at ?b ?r)) (not (free ?g))))

  (:action drop
    :parameters (?b - ball ?r - room ?g - gripper)
    :precondition (and (carries ?g ?b) (robot-at ?r))
    :effect (and (ball-at ?b ?r) (free ?g) (not (carries ?g ?b)))))

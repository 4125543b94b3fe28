; Robots of several kinds fetch tools and parts.  The types nest four deep:
;   object > locatable > robot > rover > heavy-rover
;   object > locatable > item > tool | part
; Actions take parameters at every level: drop takes any robot and any item,
; drive any rover (heavy rovers included), pick-part only a heavy rover.
;
; calibrate has a parameter, ?peer, that occurs ONLY in an equality and a
; negative precondition: a robot is calibrated over the radio against some
; other rover that is not broken.  Its value is constrained by nothing but its
; type (rover, so heavy rovers count too, drones do not), the inequality and
; the negation.
(define (domain typed-hierarchy)
  (:requirements :strips :typing :negative-preconditions :equality)
  (:types locatable place - object
          robot item - locatable
          drone rover - robot
          heavy-rover - rover
          tool part - item)
  (:predicates
    (at ?x - locatable ?p - place)
    (road ?a - place ?b - place)          ; static, listed both ways
    (holding ?r - robot ?i - item)
    (free ?r - robot)                     ; the robot holds nothing
    (calibrated ?r - robot)
    (broken ?r - robot))

  (:action calibrate
    :parameters (?r - robot ?peer - rover)
    :precondition (and (not (= ?r ?peer)) (not (broken ?peer)))
    :effect (calibrated ?r))

  (:action fly
    :parameters (?d - drone ?from - place ?to - place)
    :precondition (and (at ?d ?from) (calibrated ?d) (not (= ?from ?to)))
    :effect (and (at ?d ?to) (not (at ?d ?from))))

  (:action drive
    :parameters (?r - rover ?from - place ?to - place)
    :precondition (and (at ?r ?from) (road ?from ?to) (not (broken ?r)))
    :effect (and (at ?r ?to) (not (at ?r ?from))))

  (:action pick-tool
    :parameters (?r - robot ?t - tool ?p - place)
    :precondition (and (at ?r ?p) (at ?t ?p) (free ?r) (not (broken ?r)))
    :effect (and (holding ?r ?t) (not (free ?r)) (not (at ?t ?p))))

  (:action pick-part
    :parameters (?r - heavy-rover ?x - part ?p - place)
    :precondition (and (at ?r ?p) (at ?x ?p) (free ?r) (not (broken ?r)))
    :effect (and (holding ?r ?x) (not (free ?r)) (not (at ?x ?p))))

  (:action drop
    :parameters (?r - robot ?i - item ?p - place)
    :precondition (and (at ?r ?p) (holding ?r ?i))
    :effect (and (at ?i ?p) (free ?r) (not (holding ?r ?i))))

  (:action repair
    :parameters (?r - robot ?t - tool ?b - robot ?p - place)
    :precondition (and (at ?r ?p) (at ?b ?p) (holding ?r ?t)
                       (broken ?b) (not (= ?r ?b)))
    :effect (not (broken ?b))))

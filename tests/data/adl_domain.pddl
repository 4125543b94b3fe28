; Exercises what the front end handles without compiling: disjunctive and quantified
; preconditions, conditional and forall effects, constants and equality.
(define (domain lamps)
  (:requirements :adl)
  (:types lamp switch)
  (:constants master - switch)
  (:predicates (on ?l - lamp) (wired ?s - switch ?l - lamp) (broken ?l - lamp) (pressed ?s - switch)
               (all-done))
  (:action press
    :parameters (?s - switch)
    :precondition (not (pressed ?s))
    :effect (and (pressed ?s)
                 (forall (?l - lamp) (when (and (wired ?s ?l) (not (broken ?l))) (on ?l)))))
  (:action check
    :parameters ()
    :precondition (forall (?l - lamp) (or (on ?l) (broken ?l)))
    :effect (all-done))
  (:action repair
    :parameters (?l - lamp)
    :precondition (and (broken ?l) (exists (?s - switch) (and (pressed ?s) (not (= ?s master)))))
    :effect (not (broken ?l))))

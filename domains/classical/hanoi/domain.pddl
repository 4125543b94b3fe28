; Towers of Hanoi.  Discs and pegs are both places a disc can sit on; the static
; predicate (smaller ?d ?p) says that disc ?d may rest on ?p (?p is a peg or a
; larger disc).  It never changes, so a goal that puts a larger disc on a smaller
; one can never be reached.
(define (domain hanoi)
  (:requirements :strips :typing)
  (:types place - object
          disc peg - place)
  (:predicates
    (on ?d - disc ?p - place)        ; disc ?d sits directly on ?p
    (clear ?p - place)               ; nothing sits on ?p
    (smaller ?d - disc ?p - place))  ; static: ?d may be put on ?p

  (:action move
    :parameters (?d - disc ?from - place ?to - place)
    :precondition (and (on ?d ?from) (clear ?d) (clear ?to) (smaller ?d ?to))
    :effect (and (on ?d ?to) (clear ?from)
                 (not (on ?d ?from)) (not (clear ?to)))))

; Quantified preconditions of every polarity over a static relation and dynamic atoms: the
; grounder's staged expansion (a part grounded as soon as its variables are bound) must give the
; formulas of expanding every combination whole (tests/test_cli_symbolic.py).
(define (domain quantifiers)
  (:requirements :adl)
  (:types item place colour)
  (:predicates (at ?i - item ?p - place) (painted ?i - item ?c - colour) (near ?p - place ?q - place)
               (allowed ?c - colour) (done ?i - item) (checked ?p - place))
  (:action move
    :parameters (?i - item ?p - place ?q - place)
    :precondition (and (at ?i ?p) (near ?p ?q))
    :effect (and (at ?i ?q) (not (at ?i ?p))))
  (:action paint
    :parameters (?i - item ?c - colour)
    :precondition (allowed ?c)
    :effect (painted ?i ?c))
  (:action lonely
    :parameters (?i - item ?p - place)
    :precondition (and (at ?i ?p)
                       (not (exists (?q - place ?j - item) (and (near ?p ?q) (at ?j ?q) (not (= ?j ?i))))))
    :effect (done ?i))
  (:action finished
    :parameters (?i - item)
    :precondition (and (forall (?c - colour) (or (not (allowed ?c)) (painted ?i ?c)))
                       (exists (?c - colour ?p - place) (and (allowed ?c) (painted ?i ?c) (at ?i ?p))))
    :effect (done ?i))
  (:action inspect
    :parameters (?p - place)
    :precondition (not (forall (?j - item ?c - colour)
                               (or (painted ?j ?c) (not (allowed ?c))
                                   (exists (?q - place) (and (near ?p ?q) (at ?j ?q))))))
    :effect (checked ?p)))

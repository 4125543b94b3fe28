; A robot in a building of rooms joined by doors.  Doors may be locked; a key
; that fits a door unlocks it.  The robot carries at most one key.  The vault
; (a domain constant) cannot be walked into: it is entered with enter-vault,
; which needs the alarm off, and the alarm is switched off at a panel with the
; master key (another constant).
;
; Every negation carries weight: ignoring (not (locked ?d)) walks through
; locked doors, ignoring (not (hand-full)) carries two keys, ignoring
; (not (alarm-on)) or (not (= ?to vault)) gets into the vault without the alarm
; being off.  Each of those makes some problem's optimal plan shorter.
(define (domain negation)
  (:requirements :strips :typing :negative-preconditions :equality)
  (:types room door key)
  (:constants vault - room
              master - key)
  (:predicates
    (robot-in ?r - room)
    (links ?d - door ?a - room ?b - room)   ; static: door ?d joins ?a to ?b (listed both ways)
    (locked ?d - door)
    (fits ?k - key ?d - door)               ; static
    (key-in ?k - key ?r - room)
    (carrying ?k - key)
    (hand-full)                             ; the robot carries a key
    (alarm-on)
    (panel-in ?r - room))                   ; static: the alarm panel is in ?r

  (:action walk
    :parameters (?d - door ?from - room ?to - room)
    :precondition (and (robot-in ?from) (links ?d ?from ?to)
                       (not (locked ?d))
                       (not (= ?from ?to))
                       (not (= ?to vault)))
    :effect (and (robot-in ?to) (not (robot-in ?from))))

  (:action enter-vault
    :parameters (?d - door ?from - room)
    :precondition (and (robot-in ?from) (links ?d ?from vault)
                       (not (locked ?d)) (not (alarm-on)))
    :effect (and (robot-in vault) (not (robot-in ?from))))

  (:action take
    :parameters (?k - key ?r - room)
    :precondition (and (robot-in ?r) (key-in ?k ?r) (not (hand-full)))
    :effect (and (carrying ?k) (hand-full) (not (key-in ?k ?r))))

  (:action drop
    :parameters (?k - key ?r - room)
    :precondition (and (robot-in ?r) (carrying ?k))
    :effect (and (key-in ?k ?r) (not (carrying ?k)) (not (hand-full))))

  (:action unlock
    :parameters (?d - door ?k - key ?here - room ?there - room)
    :precondition (and (robot-in ?here) (links ?d ?here ?there)
                       (locked ?d) (carrying ?k) (fits ?k ?d))
    :effect (not (locked ?d)))

  (:action disarm
    :parameters (?r - room)
    :precondition (and (robot-in ?r) (panel-in ?r) (alarm-on) (carrying master))
    :effect (not (alarm-on))))

; Pack all six boxes into the tray region.
(define (problem pack-six)
  (:domain pack)
  (:objects
    b1 b2 b3 b4 b5 b6 - box
    shelf tray - region
    pz - direction)
  (:init (handempty))
  (:goal (and (exists (?l - location) (and (in ?l tray) (at b1 ?l)))
              (exists (?l - location) (and (in ?l tray) (at b2 ?l)))
              (exists (?l - location) (and (in ?l tray) (at b3 ?l)))
              (exists (?l - location) (and (in ?l tray) (at b4 ?l)))
              (exists (?l - location) (and (in ?l tray) (at b5 ?l)))
              (exists (?l - location) (and (in ?l tray) (at b6 ?l))))))

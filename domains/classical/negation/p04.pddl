; Everything at once: a locked office, the master key inside it, the alarm panel in
; the lab beyond, and a vault door that only the master key unlocks.
(define (problem negation-p04)
  (:domain negation)
  (:objects hall office lab - room
            d1 d2 d3 - door
            k1 - key)
  (:init (robot-in hall) (alarm-on)
         (links d1 hall office) (links d1 office hall)
         (links d2 office lab) (links d2 lab office)
         (links d3 hall vault) (links d3 vault hall)
         (locked d1) (locked d3)
         (fits k1 d1) (fits master d3)
         (key-in k1 hall) (key-in master office)
         (panel-in lab))
  (:goal (robot-in vault)))

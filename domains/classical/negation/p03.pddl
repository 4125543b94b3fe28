; The vault's door is open but the alarm is on; the panel and the master key are
; in the office next door.
(define (problem negation-p03)
  (:domain negation)
  (:objects hall office - room
            d1 d2 - door)
  (:init (robot-in hall) (alarm-on)
         (links d1 hall vault) (links d1 vault hall)
         (links d2 hall office) (links d2 office hall)
         (panel-in office) (key-in master office))
  (:goal (robot-in vault)))

# IDTMP-NFC (the paper's pipeline): the neural feasibility classifier screens every step of a candidate
# plan; a rejected step goes straight back to the task planner; only plans it accepts reach the motion
# planner, which refines them. Settings: checkers.nfc.checkpoint (default: the shipped NFC), checkers.nfc.beta.
name: nfc
pipeline: [nfc, motion]

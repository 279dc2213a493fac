"""``mower-calibrate``: motor models identified from a bag of the exciter's run
(``identification`` fits, ``calibrate`` reads the bag and writes the YAML).
"""

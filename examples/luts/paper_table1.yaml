# The paper's Table 1, "an example of a LUT with learned Left and Right motor
# speeds", as printed (row 1 first). The paper does not say which
# experiment or setting learned it. docs/reproduction/README.md evaluates it
# on every robot of exp1a and exp1b:
#   kilobots evaluate exp1a --setting N --lut examples/luts/paper_table1.yaml --evaluations 5
rows:            # (left, right) motor speeds in [0, 1]
  - [0.8958304382, 0.8643559063]
  - [0.4791235448, 0.6309483493]
  - [0.2605420978, 0.4704560627]
  - [0.0612328765, 0.8783525228]
  - [0.1255781651, 0.8786792431]
  - [0.5989533024, 0.8958941174]
  - [0.2688139217, 0.1218344814]
  - [0.9344603782, 0.7710112717]
  - [0.9582202760, 0.8889869242]
  - [0.8249491609, 0.0645951105]

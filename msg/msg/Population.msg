# The LUTs of one evaluated generation and the fitness each scored, on /ga/population.
string setting
uint32 trial
uint32 generation
uint32 genome_len        # genes per individual (20: left, right of rows 1 to 10)
float64[] genes          # individual 0's genes, then individual 1's, ...
float64[] fitness        # one per individual

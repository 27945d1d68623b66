# One generation of one trial, on /ga/generation (the columns of generations.csv).
string setting
uint32 trial
uint32 generation
float64 group_performance
float64 best_fitness
float64 mean_fitness
float64 mean_left
float64 mean_right
float64 mean_light_distance_m
float64 phototaxis_fraction
float64 clusters
float64 largest_cluster_fraction

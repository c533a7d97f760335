"""The paper's figures that ``owmr reproduce`` sets ours beside.

Kim, Suh & Han (2020), "Development of a Hybrid Path Planning Algorithm and a
Bio-Inspired Control for an Omni-Wheel Mobile Robot", section 5. Each value is
quoted as printed, with its section; units are the paper's (its point-to-point
"RMS error" has none: owmr.metrics says how we read it).
"""

# 5.1.1, Fig. 8: (0, 0, 0) -> (12 m, 11 m, 2 pi / 3) under 3 % position uncertainty.
P2P = {"bls": {"rms_m": 5.69, "settling_s": 10.83}, "pid": {"rms_m": 5.70, "settling_s": 11.02}}

# 5.1.2, Fig. 9: circular path tracking (the circle's size is not given).
CIRCLE = {"bls": {"rms_m": 0.1886}, "pid": {"rms_m": 0.2074}}

# 5.1.3, Fig. 10: a target moving randomly over 30 m in all (its law is not given).
RANDOM_TARGET = {"bls": {"rms_m": 0.23}, "pid": {"rms_m": 0.33}}

# 4.1, Table 2: the travel distance in pixels per downscaling factor k (its times and
# increases are in host_sim/planner/bench/table2.py, which measures ours).
TABLE2_PX = {1: 863.01, 2: 864.18, 3: 863.6, 5: 867.7, 6: 868.87, 10: 873.55, 15: 873.55}

# 5.2.2, Fig. 12: each path generation of the dynamic run, s.
DYNAMIC_PLAN_S = {"astar": [1348.12, 577.13, 22.15], "hybrid": [1.18, 0.82, 0.19]}

# 5.2.3, Figs. 14 and 15: the valet robots' travel distances, m. For the interacting
# run the paper quotes A*'s distances of the independent run again.
VALET = {
    "independent": {"R1": {"astar_m": 32.63, "hybrid_m": 33.02}, "R2": {"astar_m": 33.80, "hybrid_m": 33.13}},
    "interacting": {"R1": {"astar_m": 32.63, "hybrid_m": 36.90}, "R2": {"astar_m": 33.80, "hybrid_m": 37.54}},
}

SECTIONS = {"p2p": "5.1.1, Fig. 8", "circle": "5.1.2, Fig. 9", "random_target": "5.1.3, Fig. 10",
            "table2": "4.1, Table 2", "warehouse_static": "5.2.1, Table 3 and Fig. 11",
            "warehouse_dynamic": "5.2.2, Fig. 12", "valet": "5.2.3, Figs. 13-15"}

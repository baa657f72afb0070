# coadm.yaml on the multi-rotor: the name the shipped actor models/coadm-multirotor-forest20
# was trained under (its run.json's command). Same as `--config coadm.yaml --uav multirotor`.
base: coadm.yaml
airframe: multirotor
description: "COADM (no planner in training), multirotor, forest"

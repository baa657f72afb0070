# coadm.yaml on the fixed-wing: the name the shipped actor models/coadm-fixedwing-forest20
# was trained under (its run.json's command). Same as `--config coadm.yaml --uav fixedwing`.
base: coadm.yaml
airframe: fixedwing
description: "COADM (no planner in training), fixedwing, forest"

# coadm-bc.yaml on the fixed-wing: the name the shipped actor models/coadm-bc-fixedwing-forest20
# was trained under (its run.json's command). Same as `--config coadm-bc.yaml --uav fixedwing`.
base: coadm-bc.yaml
airframe: fixedwing
description: "COADM-BC (COADM distilled from PICO), fixedwing, forest"

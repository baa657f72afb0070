# coadm-bc.yaml on the multi-rotor: the name the shipped actor models/coadm-bc-multirotor-forest20
# was trained under (its run.json's command). Same as `--config coadm-bc.yaml --uav multirotor`.
base: coadm-bc.yaml
airframe: multirotor
description: "COADM-BC (COADM distilled from PICO), multirotor, forest"

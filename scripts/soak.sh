#!/usr/bin/env bash
# The fault soak of issue 11, outside the default suite: coadm launch with
# the cloud killed by SIGKILL at random moments COADM_FAULT_CYCLES times (20
# by default; the suite runs 3), plus a killed edge and a killed broker
# (tests/edgecloud/launch_faults_test.cpp). Builds the test first.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh edgecloud_launch_faults_test coadm >/dev/null
COADM_FAULT_CYCLES="${COADM_FAULT_CYCLES:-20}" ./build/tests/edgecloud/edgecloud_launch_faults_test "$@"

# Static against dynamic triggering (Gomberg et al. 1998) on the
# rate-and-state stick-slip cycle: clock advance and triggering threshold
# against phase for a shear-stress step and a Gaussian shear pulse of the
# same 0.05 MPa peak.  triggering figure experiments/triggering/static-dynamic.yaml -o figures/
figure: static-dynamic
title: "static against dynamic triggering of a rate-and-state spring-slider"
static: rsf-static-step.yaml
dynamic: rsf-dynamic-gaussian.yaml

# Yade's CPM bonded-sphere model in a tension test, timed: the side-by-side
# CPU comparison of benches/yade_compare.sh (run by it; needs Yade).
#   yade -n -x -j THREADS benches/yade_cpm.py STEPS [ROUNDS]
# ~8,000 spheres in a hexagonal packing of the reduced mastic prism
# (50 × 6.25 × 80 mm), bonded by CPM contacts (~48,000 interactions), the
# bottom layer fixed and the top layer pulled at a constant velocity.
# Prints `yade_interaction_updates_per_s: X` last (the median of the rounds).
import sys, time
from yade import pack, utils
from yade.wrapper import *
import math

steps = int(sys.argv[1]) if len(sys.argv) > 1 else 2000
# Timed rounds of `steps` each (one continuing run); the last line is their median.
rounds = int(sys.argv[2]) if len(sys.argv) > 2 else 1
if steps < 1 or rounds < 1:
    sys.exit("yade_cpm.py: STEPS and ROUNDS must be at least 1")
r = 0.75e-3
O.materials.append(CpmMat(young=3.0e9, poisson=0.2, frictionAngle=math.atan(0.5),
                          sigmaT=6.12e6, epsCrackOnset=1e-4, relDuctility=30,
                          density=2400))
sp = pack.regularHexa(pack.inAlignedBox((0, 0, 0), (0.05, 0.00625, 0.08)), radius=r, gap=0)
O.bodies.append(sp)
zs = [b.state.pos[2] for b in O.bodies]
zmin, zmax = min(zs), max(zs)
for b in O.bodies:
    if b.state.pos[2] < zmin + r:
        b.state.blockedDOFs = 'xyzXYZ'
    elif b.state.pos[2] > zmax - r:
        b.state.blockedDOFs = 'xyzXYZ'
        b.state.vel = (0, 0, 8e-4)
O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb(aabbEnlargeFactor=1.5)]),
    InteractionLoop(
        [Ig2_Sphere_Sphere_ScGeom(interactionDetectionFactor=1.5)],
        [Ip2_CpmMat_CpmMat_CpmPhys()],
        [Law2_ScGeom_CpmPhys_Cpm()],
    ),
    NewtonIntegrator(damping=0.7),
]
O.dt = 0.5 * utils.PWaveTimeStep()
O.step()
# Bonds made: from now on only existing interactions (as CPM's examples).
for e in O.engines:
    if isinstance(e, InsertionSortCollider):
        e.boundDispatcher.functors[0].aabbEnlargeFactor = 1.0
    if isinstance(e, InteractionLoop):
        e.geomDispatcher.functors[0].interactionDetectionFactor = 1.0
O.run(20, True)
n_int = sum(1 for i in O.interactions if i.isReal)
rates = []
for _ in range(rounds):
    t0 = time.time()
    O.run(steps, True)
    wall = time.time() - t0
    rates.append(n_int * steps / wall)
rates_sorted = sorted(rates)
mid = len(rates_sorted) // 2
median = rates_sorted[mid] if len(rates_sorted) % 2 else 0.5 * (rates_sorted[mid - 1] + rates_sorted[mid])
print("yade_spheres: %d" % len(O.bodies))
print("yade_interactions: %d" % n_int)
print("yade_threads: %d" % O.numThreads)
print("yade_rounds: %d of %d steps: %s" % (rounds, steps, ", ".join("%.4e" % r for r in rates)))
print("yade_interaction_updates_per_s: %.4e" % median)

// The per-member part of a batch's control period in C, for benchmarks/bench_native.py only:
// each listed member takes k physics steps, then its qpos, qvel, sensordata and sensor history
// are copied into rows of the batch's arrays (what Worlds.gather and gather_history do in
// Python). The same mj_step calls on the same data: the numbers are those of the Python loop.
#include <string.h>
#include <mujoco/mujoco.h>

void wmr_step_batch(const unsigned long long* models, const unsigned long long* datas,
                    const long long* ids, int nid, int k,
                    double* Q, double* V, double* S, double* H) {
  for (int j = 0; j < nid; j++) {
    long long i = ids[j];
    const mjModel* m = (const mjModel*)models[i];
    mjData* d = (mjData*)datas[i];
    for (int s = 0; s < k; s++) {
      mj_step(m, d);
    }
    memcpy(Q + i * m->nq, d->qpos, sizeof(double) * m->nq);
    memcpy(V + i * m->nv, d->qvel, sizeof(double) * m->nv);
    memcpy(S + i * m->nsensordata, d->sensordata, sizeof(double) * m->nsensordata);
    memcpy(H + i * m->nhistory, d->history, sizeof(double) * m->nhistory);
  }
}

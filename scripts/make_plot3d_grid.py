# Writes a curvilinear PLOT3D grid NI NJ NK as OUT.xyz and OUT.q (big-endian float32,
# no record markers): the big meshes of docs/performance.md. Usage:
#   /usr/bin/python3 scripts/make_plot3d_grid.py 110 110 110 /tmp/g64   (6.5 M tets)
import sys, numpy as np
ni, nj, nk = map(int, sys.argv[1:4]); out = sys.argv[4]
i = np.linspace(0, 1, ni, dtype=np.float32)
j = np.linspace(0, 1, nj, dtype=np.float32)
k = np.linspace(0, 1, nk, dtype=np.float32)
K, J, I = np.meshgrid(k, j, i, indexing='ij')  # i fastest in C order of (k,j,i)
x = I + 0.02 * np.sin(6 * J); y = J + 0.02 * np.sin(5 * K); z = K + 0.02 * np.sin(4 * I)
hdr = np.array([ni, nj, nk], dtype='>i4').tobytes()
with open(out + '.xyz', 'wb') as f:
    f.write(hdr)
    for a in (x, y, z): f.write(a.astype('>f4').tobytes())
with open(out + '.q', 'wb') as f:
    f.write(hdr); f.write(np.array([0.5, 0, 1e6, 0], dtype='>f4').tobytes())
    rho = 1 + 0.5 * np.sin(3 * I) * np.cos(4 * J) * np.sin(2 * K + 1)
    f.write(rho.astype('>f4').tobytes())
    for a in (I, J, K): f.write((rho * a).astype('>f4').tobytes())
    f.write((2 + rho).astype('>f4').tobytes())

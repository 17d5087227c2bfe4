#!/usr/bin/env python3
# A session's ground-truth camera poses as a TUM file: T_W_C = T_W_B T_B_C at each cam0 frame
# (t_ns + timeshift_cam_imu), as geoposed bench computes its camera truth. A developer's tool
# (docs/BENCHMARKS.md, "COLMAP on an export"): /usr/bin/python3 truth_camera_tum.py SESSION OUT.tum
import sys, numpy as np, yaml
sess, out = sys.argv[1], sys.argv[2]
y = yaml.safe_load(open(f'{sess}/session.yaml'))
T_C_B = np.array(y['cam0']['T_cam_imu'], float); T_B_C = np.linalg.inv(T_C_B)
dt = float(y['cam0'].get('timeshift_cam_imu', 0))
gt = np.loadtxt(f'{sess}/state_groundtruth_estimate0/data.csv', delimiter=',', comments='#')
cams = [int(l.split(',')[0]) for l in open(f'{sess}/cam0/data.csv') if l[0].isdigit()]
def R(q):
    w,x,yq,z = q/np.linalg.norm(q)
    return np.array([[1-2*(yq*yq+z*z),2*(x*yq-w*z),2*(x*z+w*yq)],[2*(x*yq+w*z),1-2*(x*x+z*z),2*(yq*z-w*x)],[2*(x*z-w*yq),2*(yq*z+w*x),1-2*(x*x+yq*yq)]])
def q_of(Rm):
    w = np.sqrt(max(0,1+Rm[0,0]+Rm[1,1]+Rm[2,2]))/2
    x = np.copysign(np.sqrt(max(0,1+Rm[0,0]-Rm[1,1]-Rm[2,2]))/2, Rm[2,1]-Rm[1,2])
    yq = np.copysign(np.sqrt(max(0,1-Rm[0,0]+Rm[1,1]-Rm[2,2]))/2, Rm[0,2]-Rm[2,0])
    z = np.copysign(np.sqrt(max(0,1-Rm[0,0]-Rm[1,1]+Rm[2,2]))/2, Rm[1,0]-Rm[0,1])
    return np.array([w,x,yq,z])
with open(out,'w') as f:
    for t in cams:
        tb = t + dt*1e9
        i = np.searchsorted(gt[:,0], tb)
        if i == 0 or i >= len(gt): continue
        a = (tb-gt[i-1,0])/(gt[i,0]-gt[i-1,0])
        p = (1-a)*gt[i-1,1:4] + a*gt[i,1:4]
        q0, q1 = gt[i-1,4:8], gt[i,4:8]
        if np.dot(q0,q1) < 0: q1 = -q1
        q = (1-a)*q0 + a*q1
        T = np.eye(4); T[:3,:3] = R(q); T[:3,3] = p
        T = T @ T_B_C
        qc = q_of(T[:3,:3])
        f.write('%.9f %.9f %.9f %.9f %.9f %.9f %.9f %.9f\n' % (t*1e-9, *T[:3,3], qc[1], qc[2], qc[3], qc[0]))

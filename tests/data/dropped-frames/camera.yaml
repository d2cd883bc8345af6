%YAML:1.0
---
image_width: 640
image_height: 360
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 360., 0., 321., 0., 360., 1.7850000000000000e+02, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 5
   cols: 1
   dt: d
   data: [ -1.2000000000000000e-01, 5.9999999999999998e-02,
       5.9999999999999995e-04, -4.0000000000000002e-04,
       -1.0000000000000000e-02 ]
plane_rvec: !!opencv-matrix
   rows: 3
   cols: 1
   dt: d
   data: [ -1.7566410594755499e-02, 2.6102953702614753e-02,
       8.4974632791862056e-03 ]
plane_tvec: !!opencv-matrix
   rows: 3
   cols: 1
   dt: d
   data: [ -2.4881516115239468e+00, -1.2704288094921512e+00,
       2.6872479116262418e+00 ]

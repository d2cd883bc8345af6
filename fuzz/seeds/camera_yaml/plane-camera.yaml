%YAML:1.0
---
image_width: 640
image_height: 360
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 3.5995593317330543e+02, 0., 3.2097497628565719e+02, 0.,
       3.5995463609546431e+02, 1.7851440359323698e+02, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 5
   cols: 1
   dt: d
   data: [ -1.1983678080205139e-01, 5.9587393946488480e-02,
       5.9502690343683296e-04, -4.0653868012430135e-04,
       -9.7177390142015267e-03 ]
plane_rvec: !!opencv-matrix
   rows: 3
   cols: 1
   dt: d
   data: [ -1.7507506502829756e-02, 2.6258675103413714e-02,
       8.5101325714733722e-03 ]
plane_tvec: !!opencv-matrix
   rows: 3
   cols: 1
   dt: d
   data: [ -2.4879396483176377e+00, -1.2705541557071780e+00,
       2.6871524060106085e+00 ]
rms: 1.5960247859731547e-02
avg_reprojection_error: 1.5960247859731547e-02
nframes: 14.
plane_rms: 2.4859783493104744e-02
plane_origin_x_m: 1.7800000000000000e+00
plane_origin_z_m: 8.0000000000000004e-01
per_view_reprojection_errors: !!opencv-matrix
   rows: 14
   cols: 1
   dt: d
   data: [ 1.3824494792635464e-02, 8.7886015040510475e-03,
       2.1256062983937021e-02, 2.0010779181960509e-02,
       1.3165404864389173e-02, 1.6664542790321230e-02,
       1.3038947757802033e-02, 1.8037530692007139e-02,
       1.1350482628690071e-02, 1.4108911013521996e-02,
       1.2245402175653676e-02, 9.5865891180487699e-03,
       1.9256275173057797e-02, 1.4651175456278781e-02 ]
views: "/tmp/cmp/campaigns/tiny/calib/view_01.png;/tmp/cmp/campaigns/tiny/calib/view_02.png;/tmp/cmp/campaigns/tiny/calib/view_03.png;/tmp/cmp/campaigns/tiny/calib/view_04.png;/tmp/cmp/campaigns/tiny/calib/view_05.png;/tmp/cmp/campaigns/tiny/calib/view_06.png;/tmp/cmp/campaigns/tiny/calib/view_07.png;/tmp/cmp/campaigns/tiny/calib/view_08.png;/tmp/cmp/campaigns/tiny/calib/view_09.png;/tmp/cmp/campaigns/tiny/calib/view_10.png;/tmp/cmp/campaigns/tiny/calib/view_11.png;/tmp/cmp/campaigns/tiny/calib/view_12.png;/tmp/cmp/campaigns/tiny/calib/view_13.png;/tmp/cmp/campaigns/tiny/calib/view_14.png"
plane_image: "/tmp/cmp/campaigns/tiny/calib/plane.png"

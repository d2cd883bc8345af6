%YAML:1.0
---%YAML:1.0
-§--
image_width: 640
image_h
imagee
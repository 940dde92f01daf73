# appliance/landmarks/dlib: dlib's frontal face detector and 68-point shape predictor (the adapter to dlib).

# appliance/landmarks/extra: the paper's extra points 68-73 estimated from the scan's geometry and texture.

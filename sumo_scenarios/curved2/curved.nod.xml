<?xml version="1.0" encoding="UTF-8"?>
<!-- A 2-lane road: 200 m straight, a 90 degree left curve of radius 500 m, 300 m straight. -->
<nodes>
    <node id="start" x="0.00" y="0.00"/>
    <node id="end" x="700.00" y="800.00"/>
</nodes>

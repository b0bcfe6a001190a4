<?xml version="1.0" encoding="UTF-8"?>
<!-- Signalized four-way crossing with 200 m arms. -->
<nodes>
    <node id="center" x="0.0" y="0.0" type="traffic_light"/>
    <node id="north" x="0.0" y="200.0" type="priority"/>
    <node id="south" x="0.0" y="-200.0" type="priority"/>
    <node id="east" x="200.0" y="0.0" type="priority"/>
    <node id="west" x="-200.0" y="0.0" type="priority"/>
</nodes>

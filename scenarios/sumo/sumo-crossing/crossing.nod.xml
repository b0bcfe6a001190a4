<?xml version="1.0" encoding="UTF-8"?>
<!-- Unsignalized four-way crossing: the east-west main road has priority, the north-south side road yields. -->
<nodes>
    <node id="center" x="0.0" y="0.0" type="priority"/>
    <node id="north" x="0.0" y="200.0" type="priority"/>
    <node id="south" x="0.0" y="-200.0" type="priority"/>
    <node id="east" x="200.0" y="0.0" type="priority"/>
    <node id="west" x="-200.0" y="0.0" type="priority"/>
</nodes>

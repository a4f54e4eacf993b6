<!-- A small room for imageform's [mitsuba] example (scene file mitsuba_room.toml).
     Units: metres (the scene file says unit = 1000 mm per unit). The room is 2 m wide,
     2 m high and 3 m deep, open towards the camera (z < 0); the ceiling light is 0.5 x 0.5 m.
     A sensor and an integrator are included as a Mitsuba user would have them: imageform
     drops both (one warning line) and uses the scene file's [camera] and [render]. -->
<scene version="3.0.0">
    <default name="wall_colour" value="0.7, 0.7, 0.7"/>
    <default name="light_luminance" value="2000"/>   <!-- cd/m^2 in an illuminance scene -->

    <integrator type="path"><integer name="max_depth" value="6"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="45"/>
        <transform name="to_world"><lookat origin="0, 1, -2" target="0, 1, 0" up="0, 1, 0"/></transform>
        <film type="hdrfilm"><integer name="width" value="64"/><integer name="height" value="64"/></film>
    </sensor>

    <bsdf type="diffuse" id="wall"><rgb name="reflectance" value="$wall_colour"/></bsdf>
    <bsdf type="roughconductor" id="metal">
        <string name="material" value="Al"/><float name="alpha" value="0.2"/>
    </bsdf>

    <!-- floor (y = 0), ceiling (y = 2), back wall (z = 3), side walls (x = -1, x = 1) -->
    <shape type="rectangle">
        <transform name="to_world"><scale x="1" y="1.5"/><rotate x="1" angle="-90"/><translate y="0" z="1.5"/></transform>
        <ref id="wall"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale x="1" y="1.5"/><rotate x="1" angle="90"/><translate y="2" z="1.5"/></transform>
        <ref id="wall"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><rotate y="1" angle="180"/><translate y="1" z="3"/></transform>
        <ref id="wall"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale x="1.5" y="1"/><rotate y="1" angle="90"/><translate x="-1" y="1" z="1.5"/></transform>
        <ref id="wall"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale x="1.5" y="1"/><rotate y="1" angle="-90"/><translate x="1" y="1" z="1.5"/></transform>
        <ref id="wall"/>
    </shape>

    <!-- a metal sphere and a white box on the floor -->
    <shape type="sphere">
        <point name="center" x="-0.4" y="0.35" z="1.8"/><float name="radius" value="0.35"/>
        <ref id="metal"/>
    </shape>
    <shape type="cube">
        <transform name="to_world"><scale value="0.25"/><rotate y="1" angle="30"/><translate x="0.45" y="0.25" z="1.4"/></transform>
        <ref id="wall"/>
    </shape>

    <!-- the ceiling light, facing down -->
    <shape type="rectangle">
        <transform name="to_world"><scale value="0.25"/><rotate x="1" angle="90"/><translate y="1.99" z="1.5"/></transform>
        <emitter type="area"><rgb name="radiance" value="$light_luminance"/></emitter>
    </shape>
</scene>
